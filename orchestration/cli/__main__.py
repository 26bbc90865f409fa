"""``python -m orchestration.cli``: the same as the ``subjugator`` console script."""
from orchestration.cli.main import entry

entry()
