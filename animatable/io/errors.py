"""The one exception a user's file raises."""


class InputError(Exception):
    """A file we cannot read or rig; the message names the file and the problem in one line."""
