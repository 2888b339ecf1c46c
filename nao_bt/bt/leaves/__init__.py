"""The project's leaves; importing this package registers every one of them."""

from nao_bt.bt.leaves import wait  # noqa: F401
