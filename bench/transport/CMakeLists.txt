# (filled by the DDS owner)
