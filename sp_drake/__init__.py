"""Semantic placement testbed on Drake."""
