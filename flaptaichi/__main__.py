"""`python -m flaptaichi` is the `flaptaichi` command."""
from .cli import main

main()
