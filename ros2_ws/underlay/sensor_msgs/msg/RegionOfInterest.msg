# A subwindow of an image.
uint32 x_offset  # leftmost pixel of the ROI
uint32 y_offset  # topmost pixel of the ROI
uint32 height    # height of ROI
uint32 width     # width of ROI
bool do_rectify  # true if a distinct rectified ROI should be calculated
