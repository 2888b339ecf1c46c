"""The project's leaves; importing this package registers every one of them."""

from nao_bt.bt.leaves import (  # noqa: F401
    approach_object,
    explore,
    follow,
    grasp,
    learning,
    navigate,
    reflex,
    targets,
    trial,
    wait,
)
