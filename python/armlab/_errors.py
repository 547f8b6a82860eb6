"""The exceptions armlab raises. Their message is the command line's one-line message."""


class ArmlabError(Exception):
    """Anything armlab could not do (the CLI's exit code 1)."""


class InputError(ArmlabError, ValueError):
    """Bad input: a scene, URDF, key or value is wrong (the CLI's exit code 2).

    Beside the one-line message, the parts of it where armlab knows them (None otherwise):
    ``file`` (the scene or input file), ``key`` (the key path, e.g. ``controller.kp.1``, or the
    argument, e.g. ``tau``), ``expected`` (what was expected) and ``got`` (what was found).
    """

    def __init__(self, message, file=None, key=None, expected=None, got=None):
        super().__init__(message)
        self.file = file
        self.key = key
        self.expected = expected
        self.got = got


# Shown as armlab.ArmlabError / armlab.InputError in tracebacks.
ArmlabError.__module__ = "armlab"
InputError.__module__ = "armlab"
