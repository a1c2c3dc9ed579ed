"""The symbolic objects of the papers: dead zone, filtered error, plant classes, design checks."""
