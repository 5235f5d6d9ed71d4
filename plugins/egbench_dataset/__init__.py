"""Replays stored ground-truth contact sets as a contact generator (for validating dataset labels)."""
