"""``python -m subjugator.cli``: the same as the ``subjugator`` console script."""
from subjugator.cli.main import entry

entry()
