"""syncguard.verifier."""
