# filled by the actors work
