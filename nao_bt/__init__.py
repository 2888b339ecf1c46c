"""nao_bt: neural, map-learning navigation for a simulated Nao humanoid."""

from nao_bt.errors import NaoBtError

__all__ = ["NaoBtError"]
__version__ = "0.1.0"
