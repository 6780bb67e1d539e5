"""syncguard.planner."""
