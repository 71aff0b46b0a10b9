"""Tactics: learned and scripted policies that pick a primitive per robot."""
