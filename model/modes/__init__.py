"""The environments a run happens in: the scripted arrivals, spatial search, failures."""
