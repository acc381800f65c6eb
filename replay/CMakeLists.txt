# filled by the replay work
