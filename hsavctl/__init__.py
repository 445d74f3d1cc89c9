"""hsavctl: simulate and study the DSC + RBF-network controller of a generic hypersonic vehicle."""

__version__ = "0.1.0"
