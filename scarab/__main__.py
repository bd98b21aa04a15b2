"""``python -m scarab`` is the ``scarab`` command."""
from .cli.main import main

main()
