# (filled by the component's owner)
