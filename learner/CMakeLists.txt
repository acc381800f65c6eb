# filled by the learner work
