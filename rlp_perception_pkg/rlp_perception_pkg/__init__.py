"""Pattern reduction and repaint (PRR), the SPR reward and metrics; perception_node."""
