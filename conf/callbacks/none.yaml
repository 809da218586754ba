# No callbacks besides the Curriculum (which always runs): callbacks=none.
{}
