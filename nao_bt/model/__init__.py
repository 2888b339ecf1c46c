"""The paper's sensorimotor map model, numpy and scipy only."""
