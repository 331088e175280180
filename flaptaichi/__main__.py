"""`python -m flaptaichi` is the `flaptaichi` command."""
from flaptaichi.cli.entry import main

main()
