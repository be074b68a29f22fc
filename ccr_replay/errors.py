"""The root of ccr-replay's exception tree.

Every package defines its own error types as subclasses of `CcrReplayError` (for example
`ccr_replay.io.LogError`). The command line turns any `CcrReplayError` into one line on stderr
and exit code 2; anything else is a bug and keeps its traceback.
"""


class CcrReplayError(Exception):
    """Bad input or an unusable configuration, explained in one line.

    The message must name the file, topic or field concerned, so that the user can act on it
    without a traceback.
    """
