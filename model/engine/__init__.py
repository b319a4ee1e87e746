"""Time and delivery: the event loop over Mesa's clock, the message network, the wave engine."""
