"""The project's refusals: errors whose message says what is wrong (a config key, a file) and how to go on.

Entry points (`research.cli`) print a refusal's message as one line and exit with status 1; any other
exception keeps its traceback. `--traceback` (or the variable RESEARCH_TRACEBACK=1) shows a refusal's too.
"""

from __future__ import annotations


class Refusal(Exception):
    """Bad input or state that the user can fix; the message alone tells them how."""

    # The entry point ends the process right after the message, without the interpreter's clean-up, where that
    # clean-up would crash (HDF5 closing a file whose writes failed).
    exit_at_once: bool = False
