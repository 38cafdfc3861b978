"""``python -m sphimpact`` runs the command-line interface."""
from sphimpact.cli import main

if __name__ == "__main__":
    main()
