"""``python -m syncguard``: the ``syncguard`` command."""

from syncguard.cli import main

if __name__ == "__main__":
    main()
