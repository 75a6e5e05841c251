"""``python -m lead1.cli``: the ``lead1`` command."""
from lead1.cli import main

if __name__ == "__main__":
    main()
