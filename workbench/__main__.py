"""``python -m workbench`` runs the command line (see :mod:`workbench.cli`)."""

from workbench.cli import main

if __name__ == "__main__":  # not on a mere import (the API reference's inspection imports every module)
    main()
