"""Controllers: the paper's DSC with RBF networks, the PI velocity loop, and an open-loop schedule."""
