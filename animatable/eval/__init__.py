"""Looking at and measuring rigs: previews now, the paper's metrics later."""
