"""``python -m covproof``: the same entry point as the ``covproof`` script."""

from covproof.cli import main

if __name__ == "__main__":
    main()
