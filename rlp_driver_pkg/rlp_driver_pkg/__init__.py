"""Serial bridge to the pan-tilt board (protocol, firmware core, emulator), driver_node and camera_node."""
