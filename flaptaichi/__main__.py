"""`python -m flaptaichi` is the `flaptaichi` command."""
from flaptaichi.cli.app import main

main()
