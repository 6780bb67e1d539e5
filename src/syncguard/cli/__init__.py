"""syncguard.cli."""
