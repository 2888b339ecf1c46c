"""The one place pybullet is imported: its C-level build banner on stderr is silenced, so a rejected input prints one line."""

from __future__ import annotations

from nao_bt.quiet import quiet_stderr

with quiet_stderr():
    import pybullet  # the banner "pybullet build time: ..." goes to /dev/null
    import pybullet_data

__all__ = ["pybullet", "pybullet_data"]
