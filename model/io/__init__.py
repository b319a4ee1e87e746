"""What users touch: the command line, the browser view, drawings, the rule table as text."""
