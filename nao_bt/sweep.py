"""Entry point of ``python -m nao_bt.sweep``; the command lives in nao_bt.cli.sweep."""

from nao_bt.cli.sweep import cli, main

__all__ = ["cli", "main"]

if __name__ == "__main__":
    cli()
