"""The symbolic model: the only place where physics is written."""
