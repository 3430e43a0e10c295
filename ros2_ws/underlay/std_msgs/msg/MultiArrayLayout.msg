MultiArrayDimension[] dim # Array of dimension properties
uint32 data_offset        # padding elements at front of data
