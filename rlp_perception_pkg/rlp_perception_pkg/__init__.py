"""Pattern reduction and repaint (PRR), the SPR reward and metrics; perception_node.

    prr              PRR (Algorithm 1): PRR for one frame, BatchPRR for N environments
    reward           SPR reward and episode bookkeeping (eqs 17-24): SPRReward
    metrics          remaining ratio (eq 25), Hausdorff distance, LaserPath
    perception_node  the ROS 2 node
    synthetic        synthetic board scenes for tests and benchmarks
"""
