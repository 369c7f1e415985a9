"""Descriptions (DESCR) of the datasets, shipped as package data."""
