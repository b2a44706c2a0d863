"""Semantic-placement perception: SP methods behind one interface, and what they need."""
