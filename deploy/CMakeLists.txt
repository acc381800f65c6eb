# filled by the deploy work
