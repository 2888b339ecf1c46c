"""Entry point of ``python -m nao_bt.tree``; the command lives in nao_bt.cli.tree."""

from nao_bt.cli.tree import cli, main

__all__ = ["cli", "main"]

if __name__ == "__main__":
    cli()
