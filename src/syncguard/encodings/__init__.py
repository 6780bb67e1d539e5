"""syncguard.encodings."""
