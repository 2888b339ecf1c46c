"""Entry point of ``python -m nao_bt.run``; the command lives in nao_bt.cli.run."""

from nao_bt.cli.run import cli, main

__all__ = ["cli", "main"]

if __name__ == "__main__":
    cli()
