"""SB3 training of the residual policy (arrives with the residual issue)."""
