"""Files in and out: readers, the generator, deck declarations, the deck runner."""
