"""Entry point of ``python -m nao_bt.view``; the command lives in nao_bt.cli.view."""

from nao_bt.cli.view import cli, main

__all__ = ["cli", "main"]

if __name__ == "__main__":
    cli()
