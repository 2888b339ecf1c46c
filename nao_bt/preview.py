"""Entry point of ``python -m nao_bt.preview``; the command lives in nao_bt.cli.preview."""

from nao_bt.cli.preview import cli, main

__all__ = ["cli", "main"]

if __name__ == "__main__":
    cli()
