"""``python -m syncguard``: the ``syncguard`` command."""

from syncguard.cli.main import main

if __name__ == "__main__":
    main()
