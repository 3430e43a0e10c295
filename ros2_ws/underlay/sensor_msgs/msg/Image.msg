# An uncompressed image; (0, 0) is at the top-left corner of the image.
std_msgs/Header header

uint32 height                # image height, that is, number of rows
uint32 width                 # image width, that is, number of columns
string encoding              # encoding of pixels (channel meaning, ordering, size)
uint8 is_bigendian           # is this data bigendian?
uint32 step                  # full row length in bytes
uint8[] data                 # actual matrix data, size is (step * rows)
