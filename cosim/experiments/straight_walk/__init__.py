"""Paper 000's experiment: the humanoid learns on the training platform to walk straight."""
