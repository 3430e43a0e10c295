"""The CNN-LSTM tracing policy, PPO with curricula, evaluation and policy_node."""
