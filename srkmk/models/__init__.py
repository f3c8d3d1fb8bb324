"""Models from the paper's numerical section."""
