"""The exceptions armlab raises. Their message is the command line's one-line message."""


class ArmlabError(Exception):
    """Anything armlab could not do (the CLI's exit code 1)."""


class InputError(ArmlabError, ValueError):
    """Bad input: a scene, URDF, key or value is wrong (the CLI's exit code 2)."""


# Shown as armlab.ArmlabError / armlab.InputError in tracebacks.
ArmlabError.__module__ = "armlab"
InputError.__module__ = "armlab"
