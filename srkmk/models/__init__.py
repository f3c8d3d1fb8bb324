"""Models: the paper's underwater vehicle (Sec. 4), Brownian motion on S², the stochastic LLG equation."""
