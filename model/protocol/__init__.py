"""The thesis's protocol: state variables, messages, the rule table, its actions and the agent."""
