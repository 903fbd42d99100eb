"""What runs decks and writes results: the main job, the accuracy sweep, the biaxial and stability studies."""
