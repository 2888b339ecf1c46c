"""Entry point of ``python -m nao_bt.learn``; the command lives in nao_bt.cli.learn."""

from nao_bt.cli.learn import cli, main

__all__ = ["cli", "main"]

if __name__ == "__main__":
    cli()
