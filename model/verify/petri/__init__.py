"""The controller's Petri net, generated from the rule table (``model.protocol.rules``)."""
