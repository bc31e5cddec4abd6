"""HIL sessions for tests: the handle (handle.Hil), its options
(options.SessionOptions), and the pytest plugin that gives them to a
user's tests (plugin.py; docs/writing-tests.md).

The names below are imported on first use: the harness reads the
project's checkout at import, which the plugin's --biped-root sets first."""

__all__ = ["Hil", "HilError", "HilTimeout", "SessionOptions"]


def __getattr__(name):
    if name in ("Hil", "HilTimeout"):
        from . import handle
        return getattr(handle, name)
    if name in ("HilError", "SessionOptions"):
        from . import options
        return getattr(options, name)
    raise AttributeError(f"module 'biped_hil.testing' has no attribute {name!r}")
