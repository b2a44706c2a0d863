"""The human-preference study: people rank the SP masks of several methods on the same
image, and the figures of the paper's HP column come from their answers.

`make` builds a study folder (from evaluation reports or plain photos), `server` serves it
to participants and stores their answers (`store`, `assign`), `results` turns the answers
into figures (`stats`). The folder layout is in `layout`; docs/study.md tells the whole story.
"""

# Where `study serve` listens unless told otherwise: this machine only.
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8050
