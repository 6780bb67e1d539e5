"""Reusable test helpers: scripted and random planners, mission builders."""
