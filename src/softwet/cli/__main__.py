"""``python -m softwet.cli``: the ``softwet`` command."""

from softwet.cli.main import main

main()
