"""Robot simulation for the grasping experiment (chapter 7): the JACO2 arm, OMPL planning, grasp trials."""
