"""How reentry-mc is installed in this Python environment, for ``scripts/test.sh``.

    python3 scripts/install_mode.py     # prints editable or regular

``editable`` for an editable install (``pip install -e .``: its ``direct_url.json`` says
``"editable": true``) and for an environment without the package (a fresh one, as CI's);
``regular`` for any other install (``pip install .``, a wheel), which test.sh then keeps
regular instead of turning it into an editable one.
"""

from __future__ import annotations

import json
from importlib import metadata

#: The distribution's name.
DISTRIBUTION = "reentry-mc"


def install_mode(distribution: str = DISTRIBUTION) -> str:
    """``editable`` or ``regular`` (see the module documentation)."""
    try:
        dist = metadata.distribution(distribution)
    except metadata.PackageNotFoundError:
        return "editable"
    text = dist.read_text("direct_url.json")
    try:
        editable = bool(json.loads(text).get("dir_info", {}).get("editable")) if text else False
    except ValueError:
        editable = False
    return "editable" if editable else "regular"


if __name__ == "__main__":
    print(install_mode())
