"""Controllers of the kiwi robot: the fuzzy adaptive predictive controller (FAPC) and its baselines."""
