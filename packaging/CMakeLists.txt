# Packaging (CPack DEB, desktop entry, AppStream, icon): filled in below.
