"""Entry point of ``python -m nao_bt.results``; the command lives in nao_bt.cli.results."""

from nao_bt.cli.results import cli, main

__all__ = ["cli", "main"]

if __name__ == "__main__":
    cli()
